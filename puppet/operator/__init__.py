"""The operator's desktop app (``puppet operator``).

See puppet/operator/app.py and docs/operator.md.
"""

import os as _os

_os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
