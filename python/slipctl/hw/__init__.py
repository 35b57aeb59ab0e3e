"""The serial hardware runner: the 1 kHz host loop that drives the motor boards.

``transport`` moves bytes (pyserial, any URL it handles), ``slipctl.proto`` turns them into
frames, ``runner`` is the state machine (ARMING / RUN / SAFE) that steps the controller,
``telemetry`` logs off the control path, ``hil`` runs the same runner against the simulated
firmware, and ``cli`` wires ``slipctl run`` and ``slipctl hil``.
"""
