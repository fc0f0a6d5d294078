"""Export of runs into other tools' formats (ROS 2 bags); heavy parts are optional extras."""
