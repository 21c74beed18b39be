"""Start the navviz web tool (see ``python app.py --help``)."""
from navviz.ui.app import main

raise SystemExit(main())
