"""`python -m aba_acquisition.bag ...` (see `cli`)."""
from .cli import main

raise SystemExit(main())
