"""``python -m thrust_estimator`` runs the ``thrust-estimator`` command line."""

import sys

from thrust_estimator.cli import main

sys.exit(main())
