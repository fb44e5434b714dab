"""The `up`, `status` and `down` subcommands (wired into orchestration/trustfly).

add_commands() needs only argparse: the rest (python3-yaml among it) is imported when a command
runs, so `trustfly setup` works before the Debian packages are installed.
"""
import argparse
import os
import signal
import sys
import time
import traceback


def build_launch(path, root, build, run_dir=None, overrides=None):
    """(Launch, run_dir) for a launch file; run_dir defaults to out/run-<launch name>."""
    from . import launch as launchfile
    from .status import default_run_dir
    name = launchfile.peek_name(path)
    run_dir = os.path.abspath(run_dir or default_run_dir(root, name))
    launch = launchfile.load(path, overrides,
                             {"run_dir": run_dir, "root": root, "build": build})
    return launch, run_dir


def detach(sup, run_dir):
    """Forks the supervisor into its own session (output in RUN_DIR/supervisor.log); returns
    once every service is ready (0) or with the supervisor's exit code if it ended first."""
    from .runner import read_json, tail
    os.makedirs(run_dir, exist_ok=True)
    log_path = os.path.join(run_dir, "supervisor.log")
    sys.stdout.flush()
    sys.stderr.flush()
    pid = os.fork()
    if pid == 0:
        rc = 1
        try:
            os.setsid()
            fd = os.open(log_path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
            os.dup2(os.open(os.devnull, os.O_RDONLY), 0)
            os.dup2(fd, 1)
            os.dup2(fd, 2)
            rc = sup.run()
        except BaseException:
            traceback.print_exc()
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(rc)
    json_path = os.path.join(run_dir, "supervisor.json")
    try:
        while True:
            wpid, status = os.waitpid(pid, os.WNOHANG)
            if wpid:
                rc = os.waitstatus_to_exitcode(status)
                print(f"[supervisor] ended before it was ready (exit code {rc}); "
                      f"{log_path}:\n{tail(log_path, 25)}", flush=True)
                return rc
            doc = read_json(json_path)
            if doc and doc.get("pid") == pid and doc.get("state") == "running":
                print(f"[supervisor] {sup.launch.name}: every service ready; supervisor pid {pid} "
                      f"runs in the background (log {log_path})\n"
                      f"  orchestration/trustfly status --run-dir {run_dir}\n"
                      f"  orchestration/trustfly down --run-dir {run_dir}", flush=True)
                return 0
            time.sleep(0.1)
    except KeyboardInterrupt:
        os.kill(pid, signal.SIGTERM)
        os.waitpid(pid, 0)
        return 128 + signal.SIGINT


def add_commands(sub, root, build):
    """Adds up/status/down to an argparse subparsers object."""
    s = sub.add_parser("up", help="start a launch file's services and supervise them",
                       description="Starts the launch file's services in order, waits for each "
                       "to be ready, restarts crashed ones (back-off, budget) and returns when "
                       "the mission ends or on SIGINT/SIGTERM. Exit codes: "
                       "orchestration/supervisor/__init__.py.")
    s.add_argument("launch", help="launch file (orchestration/launch/*.yaml)")
    s.add_argument("--run-dir", help="run dir (default out/run-<launch name>)")
    s.add_argument("--detach", action="store_true",
                   help="return once every service is ready; the supervisor stays in the "
                        "background")
    s.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a launch file parameter (repeatable)")
    s.add_argument("--domain", type=int, help="DDS domain id (default: the launch file's "
                   "domain_id, else ROS_DOMAIN_ID, else 0); refused with exit code 2 while "
                   "another running mission holds it")
    s.set_defaults(func=lambda a: cmd_up(a, root, build))
    s = sub.add_parser("status", help="the services of a running (or finished) launch")
    s.add_argument("--run-dir", help="run dir (default: the one under out/ whose supervisor runs)")
    s.add_argument("--json", action="store_true", help="supervisor.json plus each status file")
    s.set_defaults(func=lambda a: cmd_status(a, root))
    s = sub.add_parser("down", help="stop a detached supervisor and its services")
    s.add_argument("--run-dir", help="run dir (default: the one under out/ whose supervisor runs)")
    s.set_defaults(func=lambda a: cmd_down(a, root))


def cmd_status(args, root):
    from . import status
    return status.cmd_status(status.find_run_dir(root, args.run_dir), args.json)


def cmd_down(args, root):
    from . import status
    return status.cmd_down(status.find_run_dir(root, args.run_dir))


def cmd_up(args, root, build):
    from . import launch as launchfile
    from .runner import EXIT_USAGE, Supervisor
    try:
        overrides = dict(launchfile.parse_set(t) for t in args.set)
        launch, run_dir = build_launch(args.launch, root, build, args.run_dir, overrides)
        if args.domain is not None and not 0 <= args.domain <= 232:
            raise launchfile.LaunchError(f"--domain {args.domain} is outside [0, 232]")
        if args.detach and any(s.interactive for s in launch.services):
            raise launchfile.LaunchError("--detach: the launch file has an interactive service")
    except launchfile.LaunchError as e:
        print(f"[supervisor] error: {e}", file=sys.stderr, flush=True)
        return EXIT_USAGE
    sup = Supervisor(launch, run_dir, root, domain_id=args.domain)
    if args.detach:
        return detach(sup, run_dir)
    return sup.run()


def main(argv=None):
    """`python3 orchestration/supervisor up|status|down ...` (the same as via trustfly)."""
    here = os.path.dirname(os.path.abspath(__file__))
    root = os.path.dirname(os.path.dirname(here))
    build = os.path.abspath(os.environ.get("TRUSTFLY_BUILD_DIR", os.path.join(root, "build")))
    p = argparse.ArgumentParser(prog="supervisor")
    add_commands(p.add_subparsers(dest="command", required=True), root, build)
    args = p.parse_args(argv)
    return args.func(args)
