"""The drive cores' validators, from their one home, :mod:`crane_common.validation`.

Kept so the cores' imports (``from crane_drive._validation import check_range``) hold.
"""

from __future__ import annotations

from crane_common.validation import check_range, replace_checked

__all__ = ["check_range", "replace_checked"]
