"""The ``mjrotor`` command and its sub-commands (``mjrotor run``, ``analyze``, ``props``, ``mjcf``,
``sweep``); ``python -m mjrotor.run`` and the other ``python -m`` forms call the same code."""
