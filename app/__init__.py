"""ipu.app: the application layer under every front end.

The command line (``ipu.cli``), the web app (``ipu.web``), the experiment runner
(``ipu.lab``) and scripts call these modules; none of them imports another front end.

- ``tasks``: task files to checked tasks and compiled Models, with -p style parameters;
- ``planning``: a solver (or auto) on a Model, giving a ``Plan`` to show and save;
- ``policies``: policy files back to their Model, graph and replanning settings;
- ``worlds``: the worlds a policy runs in, by name (model, pymunk, tcp://HOST:PORT);
- ``trials``: the summary of a trial;
- ``pymunk_world``, ``tcp_world``: the task's bodies in the physics world and on a
  robot bridge.
"""
