"""``python -m parametric_hmm.cli``: the same as ``phmm``."""

import sys

from parametric_hmm.cli import main

sys.exit(main())
