"""A live session turns SIGINT and SIGTERM into KeyboardInterrupt (the stop
path), also in a process that inherited SIGINT ignored, as every background
job of a non-interactive shell does; closing restores the handlers."""

from __future__ import annotations

import subprocess
import sys
import textwrap

from mogbench.backends.real.stop_signals import StopSignals

CHILD = textwrap.dedent("""
    import os, signal, sys, time
    from mogbench.backends.real.stop_signals import StopSignals

    print("inherited", signal.getsignal(signal.SIGINT) is signal.SIG_IGN, flush=True)
    for sig in (signal.SIGINT, signal.SIGTERM):
        stop = StopSignals()
        try:
            os.kill(os.getpid(), sig)
            time.sleep(1.0)
            print(sig.name, "ignored", flush=True)
        except KeyboardInterrupt as e:
            print(sig.name, "interrupt", e, flush=True)
        finally:
            stop.restore()
    print("restored", signal.getsignal(signal.SIGINT) is signal.SIG_IGN, flush=True)
""")


def test_sigint_and_sigterm_interrupt_even_when_sigint_was_inherited_ignored():
    # preexec_fn sets SIGINT ignored before exec, as `cmd &` in a non-interactive shell does.
    import signal

    r = subprocess.run([sys.executable, "-c", CHILD], capture_output=True, text=True, timeout=60,
                       preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0] == "inherited True"
    assert lines[1] == "SIGINT interrupt SIGINT received"
    assert lines[2] == "SIGTERM interrupt SIGTERM received"
    assert lines[3] == "restored True"


def test_outside_the_main_thread_nothing_is_installed():
    import threading

    out = {}
    t = threading.Thread(target=lambda: out.setdefault("s", StopSignals()))
    t.start()
    t.join()
    assert not out["s"].installed
    out["s"].restore()


def test_only_a_live_backend_installs_them():
    import signal

    from mogbench.backends.real.factory import make_dry_run_backend, nominal_calibration
    from mogbench.backends.real.config import example_cell_config, parse_cell_config

    before = signal.getsignal(signal.SIGTERM)
    backend = make_dry_run_backend(parse_cell_config(example_cell_config(), "example"), nominal_calibration(),
                                   printer=None)
    assert signal.getsignal(signal.SIGTERM) is before
    backend.close()
