"""Independent references (closed forms, BVP solves, separate FE codes); never exuhoist's own."""
