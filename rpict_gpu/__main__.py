"""``python -m rpict_gpu`` is the ``rpict-gpu`` command."""

from .cli import main

main()
