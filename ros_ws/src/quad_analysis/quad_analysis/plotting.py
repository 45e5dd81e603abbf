"""
The one matplotlib set-up of the reports: the file-only backend, chosen before pyplot loads.

Every figure module imports ``plt`` (and ``matplotlib``) from here.
"""

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402  (after choosing the file-only backend)

__all__ = ['matplotlib', 'plt']
