"""Bag tooling on the mcap libraries (no rosbag2 needed): rosbag2-layout MCAP bags.

What the `lvs` commands call (their arguments are parsed in lvs_ros/cli): recorder.record
(`lvs record`), player.play (`lvs play`), info.format_info and reader.BagReader.verify (`lvs bag
info`), reader.reindex (`lvs bag reindex`). See docs/bags.md.
"""
