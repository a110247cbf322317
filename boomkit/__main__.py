"""``python -m boomkit``: the ``boomkit`` command, Ctrl-C handled as the console script's."""

from boomkit.entry import run

run()
