"""diagnostic_msgs/DiagnosticStatus levels as the cores report them: plain ints, no rclpy.

The node edge turns them into the message's ``byte`` (:func:`crane_common.ros.level_byte`).
"""

from __future__ import annotations

OK, WARN, ERROR, STALE = 0, 1, 2, 3
