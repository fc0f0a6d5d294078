"""ROS 2 without a ROS install: the controller as a live node, the simulated robot as a
ROS 2 robot, both speaking rmw_zenoh's wire format over ``eclipse-zenoh``
(``ringnav[ros2]``; ``docs/ROS2.md``). Only :mod:`.contract` loads without the extra."""
