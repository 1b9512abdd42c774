"""The loop and the outside world: the simulation scheduler and pacer (``simulation``,
``server``, ``fastpath``), ``skyloop run`` / ``fly`` and their scripting helpers
(``testing``), the MAVLink adapter and protocol services (``mavlink``) and the MCAP flight
recorder (``recording``).  The only package that imports pymavlink; never imports
:mod:`tools`."""
