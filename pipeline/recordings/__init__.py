"""Raw recordings: ROS 1 bags, ROS 2 bags (sqlite3 or MCAP storage) and plain MCAP files,
read as streams of decoded messages, and written by the recorder."""
