# Repository root on sys.path, so tests can import the independent references in validation/.
