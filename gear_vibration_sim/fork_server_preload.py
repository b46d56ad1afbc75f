"""Imported by the fork server of a dataset command's own Dask cluster (``cluster.connect``),
nowhere else: importing it ignores SIGINT in the importing process, then unblocks it.

multiprocessing's fork server imports its preload modules first, then records the signal
handlers it started with and gives them to every process it forks; so the workers it forks
ignore a terminal's Ctrl-C from birth, while the command's own handlers (Python's, and those
C code such as ``rclpy.init`` installed) stay as they were. The server was started with SIGINT
blocked (``cluster._fork_server_ignoring_sigint``): a Ctrl-C while its interpreter started is
pending, and discarded when it is unblocked here, once ignored.
"""

import signal

signal.signal(signal.SIGINT, signal.SIG_IGN)
signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
