"""What museum keeps on disk, and the processes that write it: standard library only.

It owns atomic writes and stale temp files (``atomic``), the one-writer lock of a folder
(``folder_lock``), a job folder's layout (``layout``), the record of the files museum wrote, which is all
that ``--fresh`` and a resume may ever remove (``written``), reading a job's records back (``stored``),
and whether a process is alive and when it dies (``procs``).

It imports nothing else of museum, so every other layer may use it (``tests/test_layout.py``).
"""
