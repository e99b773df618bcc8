"""The command line: the ``mjrotor`` command and its sub-commands."""
