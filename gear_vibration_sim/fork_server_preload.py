"""Imported by the fork server of a dataset command's own Dask cluster (``cluster.connect``),
nowhere else: importing it ignores SIGINT in the importing process.

multiprocessing's fork server imports its preload modules first, then records the signal
handlers it started with and gives them to every process it forks; so the workers it forks
ignore a terminal's Ctrl-C from birth, while the command's own handlers (Python's, and those
C code such as ``rclpy.init`` installed) stay as they were.
"""

import signal

signal.signal(signal.SIGINT, signal.SIG_IGN)
