"""python3 orchestration/supervisor up|status|down ... (same as orchestration/trustfly up ...)."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from supervisor.cli import main  # noqa: E402

sys.exit(main() or 0)
