"""``python -m smac_gym.soak``: see `smac_gym.soak`."""

from smac_gym.soak import main

raise SystemExit(main())
