"""A stand-in episode job for tests/sim/evaluation/test_eval_crash.py: seed 1 kills its own
worker process with SIGSEGV (what a crash in native code does); every other seed succeeds."""

import os
import signal
import time
from dataclasses import asdict


def job(spec) -> dict:
    if spec.seed == 1:
        os.kill(os.getpid(), signal.SIGSEGV)
    time.sleep(0.2)
    return {"spec": asdict(spec), "key": spec.key, "status": "ok", "metrics": {"seed": spec.seed}}
