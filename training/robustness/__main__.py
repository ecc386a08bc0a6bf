"""``python -m training.robustness``: see :mod:`training.robustness.cli`."""

from training.robustness.cli import main

raise SystemExit(main())
