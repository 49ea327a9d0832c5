import argparse
import types

from mogbench.machine import cpu_model, describe_machine


def test_cpu_model_reads_the_kernels_model_name(tmp_path):
    info = tmp_path / "cpuinfo"
    info.write_text("processor\t: 0\nvendor_id\t: AuthenticAMD\nmodel name\t: AMD EPYC 7B13\nflags\t: fpu\n")
    assert cpu_model(info) == "AMD EPYC 7B13"


def test_cpu_model_falls_back_when_the_kernel_says_nothing(tmp_path):
    info = tmp_path / "cpuinfo"
    info.write_text("processor\t: 0\nmodel name\t:\n")
    assert cpu_model(info) != ""
    assert cpu_model(tmp_path / "missing") != ""


def test_every_bench_prints_the_machine_beside_its_figures(capsys, monkeypatch):
    import mujoco

    from mogbench.cli import bench as cli_bench

    fake = types.SimpleNamespace(run_bench=lambda args: {"picks": 3})
    monkeypatch.setattr(cli_bench.importlib, "import_module", lambda name: fake)
    assert cli_bench.run(argparse.Namespace(_bench_module="x", json=False)) == 0
    out = capsys.readouterr().out.splitlines()
    machine = [line for line in out if line.startswith("machine")]
    assert len(machine) == 1 and mujoco.__version__ in machine[0]
    assert describe_machine()["mujoco"] == mujoco.__version__
