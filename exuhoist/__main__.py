"""``python -m exuhoist``: the exuhoist command."""
import sys

from .cli import main

sys.exit(main())
