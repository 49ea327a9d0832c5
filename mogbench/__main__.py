from mogbench.cli.main import main

raise SystemExit(main())
