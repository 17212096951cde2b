"""C export of the joint controllers: describe.py reads a built controller's resolved numbers,
render.py fills the Jinja2 templates of templates/ with them (legsim_ctrl.h, legsim_ctrl.c:
self-contained C99, no malloc, recursion, I/O or global mutable state), toolchain.py builds the
result for the host (cached by source hash) and for the Cortex-M4F. control/compiled.py runs the
host build in the loop; docs/deploy.md is the user's page."""
