import os
import subprocess
import sys

import pytest

from mogbench.numerics import NATIVE_ENV, PINNED_KERNELS, kernels_in_use, numerics_signature, pin_kernels, pinnable


def test_pin_sets_the_kernels_over_whatever_the_environment_asked_for():
    env = {"OPENBLAS_CORETYPE": "Sandybridge"}
    assert pin_kernels(env, can_pin=True)
    assert env == PINNED_KERNELS


def test_no_pin_where_the_kernels_cannot_run_or_when_native_kernels_are_asked_for():
    env = {"OPENBLAS_CORETYPE": "Sandybridge"}
    assert not pin_kernels(env, can_pin=False)
    assert env == {"OPENBLAS_CORETYPE": "Sandybridge"}
    env = {NATIVE_ENV: "1"}
    assert not pin_kernels(env, can_pin=True)
    assert env == {NATIVE_ENV: "1"}


def test_only_x86_64_with_avx2_and_fma_is_pinnable(tmp_path):
    info = tmp_path / "cpuinfo"
    info.write_text("processor\t: 0\nflags\t\t: fpu sse2 avx avx2 fma bmi2\n")
    assert pinnable("x86_64", info)
    assert not pinnable("aarch64", info)
    info.write_text("processor\t: 0\nflags\t\t: fpu sse2 avx\n")  # Sandy Bridge: no AVX2
    assert not pinnable("x86_64", info)
    assert not pinnable("x86_64", tmp_path / "missing")


def _blas_in_fresh_process(extra_env: dict[str, str]) -> list[str]:
    code = ("import mogbench, json; from mogbench.numerics import kernels_in_use; "
            "print(json.dumps([b.split()[-1] for b in kernels_in_use()['blas']]))")
    env = {k: v for k, v in os.environ.items() if k not in PINNED_KERNELS and k != NATIVE_ENV}
    out = subprocess.run([sys.executable, "-c", code], env={**env, **extra_env}, capture_output=True, text=True,
                         check=True)
    import json

    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.skipif(not pinnable(), reason="the pinned kernels need x86-64 with AVX2 and FMA")
def test_importing_mogbench_pins_openblas_even_against_the_environment():
    # Sandybridge (AVX) kernels run on any AVX2 machine and give other sums: the pin must win over them
    # (numpy's and scipy's OpenBLAS both)
    assert set(_blas_in_fresh_process({"OPENBLAS_CORETYPE": "Sandybridge"})) == {"Haswell"}
    assert set(_blas_in_fresh_process({"OPENBLAS_CORETYPE": "Sandybridge", NATIVE_ENV: "1"})) == {"Sandybridge"}


def test_this_process_reports_the_kernels_it_runs():
    k = kernels_in_use()
    assert k["numpy_loaded_before_pin"] is False  # conftest imports mogbench before numpy
    assert k["pinned"] is pinnable()
    if pinnable():
        assert [b.split()[-1] for b in k["blas"]] == ["Haswell"] * len(k["blas"]) and k["numpy_simd"] == "X86_V3"
        import numpy as np

        sig = numerics_signature()
        assert sig.startswith("x86_64: openblas ") and sig.endswith(f"Haswell; numpy {np.__version__} X86_V3")


def test_the_signature_does_not_depend_on_other_wheels_blas_being_loaded():
    # opencv-python-headless bundles its own OpenBLAS; loading it (perception does) must not change the
    # signature, or a process that ran perception first would record other kernels than its workers
    before = numerics_signature()
    import cv2  # noqa: F401

    assert numerics_signature() == before
