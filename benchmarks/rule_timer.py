"""A CMake rule launcher for benchmarks/bench_interfaces.py: runs one build rule and appends its
CPU seconds and command line to a log (one JSON object per line).

    python -S rule_timer.py LOG COMMAND...

CMake's ``RULE_LAUNCH_COMPILE``, ``RULE_LAUNCH_LINK`` and ``RULE_LAUNCH_CUSTOM`` put it before
every compile, link and custom command (the rosidl generators) of the Makefiles. The CPU time
is the rule's own and its descendants' (``os.wait4``), user + system. Standard library only;
``-S`` keeps the interpreter from processing site files (no ROS bootstrap re-exec per rule).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys


def main(argv: list[str]) -> int:
    log, cmd = argv[0], argv[1:]
    proc = subprocess.Popen(cmd)
    _, status, usage = os.wait4(proc.pid, 0)
    with open(log, "a") as fh:
        fh.write(json.dumps({"cpu_s": usage.ru_utime + usage.ru_stime, "cmd": cmd}) + "\n")
    return os.waitstatus_to_exitcode(status)


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
