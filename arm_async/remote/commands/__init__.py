"""The ``arm-async`` tools of a served arm, as ROS has them.

``serve`` (rosrun the arm as a node), ``call safe_move Q...`` (rosservice call: a progress bar from the
feedback, then the result), ``echo joint_states|feedback|rgb_camera/image_raw`` (rostopic echo),
``param list|get|set`` (rosparam), ``list`` (every arm the endpoints reach), ``cancel`` (cancel goals),
``router`` (a Zenoh router that several servers join, so that clients reach them all at one
endpoint). Each client tool takes ``--connect ENDPOINT`` (default: a server on this machine,
tcp/127.0.0.1:7447; repeatable for ``list``), ``--prefix`` and ``--zenoh-config``.

``add_commands`` adds the subcommands to the CLI's parser and imports nothing else; ``run`` runs one.
Without eclipse-zenoh every one of them says which extra to install.

One private module a command group, this package their public face: ``_parsers`` (every parser,
the options the client tools share and the client they name), ``_runner`` (``run``: the options'
checks, then the tool), ``_serving`` (``serve`` and ``router``), ``_action`` (``call`` and
``cancel``: the safe_move action), ``_echo`` (the topics), ``_param`` (the parameters) and
``_listing`` (``list``).
"""

from __future__ import annotations

from ._parsers import COMMANDS, DEFAULT_ENDPOINT, add_commands
from ._runner import run

__all__ = ("COMMANDS", "DEFAULT_ENDPOINT", "add_commands", "run")
