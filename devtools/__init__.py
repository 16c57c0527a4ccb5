"""What the tests and scripts/ share to run the real parts on this machine: PostgreSQL, Redis and Chromium as
subprocesses (servers.py), and the service's own processes (procs.py). Not installed with the package."""
