# Repository root on sys.path: the tests import this checkout's exuhoist (and its exuhoist.validation).
