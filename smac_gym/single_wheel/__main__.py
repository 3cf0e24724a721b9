"""``python -m smac_gym.single_wheel``: see `smac_gym.single_wheel.cli`."""

from smac_gym.single_wheel.cli import main

raise SystemExit(main())
