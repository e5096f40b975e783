#!/usr/bin/python3
"""Stand-up verdict of a run folder: the `standup` block of summary.json, report.html's table refreshed.

    deploy/report/standup_report.py RUN_DIR [--verdict]

The callers' entry point (deploy/run_demo.sh, the integration tests, the campaigns) into the one report
module, deploy/report/report.py (standup_main(): how the block and the verdict are computed). The
figures are toro_report's (it runs report.py); this draws them only when the run has none yet. With
--verdict the last line printed is a one-line verdict and the exit code is 0 on success, 1 otherwise.
"""
import os
import sys

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import report  # noqa: E402  (after the path: report.py lives next to this file)

if __name__ == "__main__":
    sys.exit(report.standup_main(sys.argv))
