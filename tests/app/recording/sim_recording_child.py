"""Child process for the crash test: records a simulated static run, reports its progress on
stdout, and at `--hold-at` seconds of run time waits on stdin, mid-run, to be killed."""
from __future__ import annotations

import argparse
import sys

from triadcal.app.recording.recorder import Recorder
from triadcal.app.session.runner import ProcedureRunner
from triadcal.estimator.runfile import RunMeta
from triadcal.estimator.trajectory import StaticPlan
from triadcal.plugins.api import DeviceContext, ManualClock
from triadcal.plugins.manager import load_plugins
from triadcal.plugins.sim import plugin as sim_plugin


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("out")
    parser.add_argument("--hold-at", type=float, required=True)
    args = parser.parse_args()
    plugins = load_plugins(discover=False, extra={"sim": sim_plugin})
    context = DeviceContext(clock=ManualClock(), instant=True)
    settings = {"preset": "static-12", "seed": 7, "noise_mg": 5.0}
    stand = plugins.registry.get("stand", "sim").create(context, **settings)
    module = plugins.registry.get("module", "sim").create(context, **settings)
    level = plugins.registry.get("level", "sim").create(context, **settings)
    stand.open(), module.open()
    recorder = Recorder(args.out, meta=RunMeta(), settings=settings, plugins=plugins.versions())
    runner = ProcedureRunner(stand, module, StaticPlan.standard(12, dwell_s=10.0), clock=context.clock,
                             recorder=recorder, level=level)

    def report(chunk) -> None:
        print(f"{chunk.t_s[-1]:.6f}", flush=True)
        if chunk.t_s[-1] >= args.hold_at:
            print("holding", flush=True)
            sys.stdin.readline()  # killed here, with the run unfinished

    runner.subscribe(report)
    print(runner.run().message, flush=True)


if __name__ == "__main__":
    main()
