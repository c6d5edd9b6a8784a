"""``python -m inertia_score``: the same as the ``inertia-score`` command."""

from ._cli import main

main()
