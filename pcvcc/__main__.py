from pcvcc.cli import main

raise SystemExit(main())
