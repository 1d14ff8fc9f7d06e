"""``python -m peginhole``: the same CLI as the ``peginhole`` console script."""

from peginhole.cli import main

main()
