"""The topic bus: the app's stand-in for ROS topics, and what travels on it.

`bus` (`Bus`, the topic catalog, thread-safe publish/subscribe with the latest
message kept), `messages` (the frozen message types, in lab units) and
`robot_state` (one robot snapshot published as encoders, joint states, `/tf`,
the tool pose and the simulator's world). The recorder subscribes to the
whole bus; replay publishes on it, so a subscriber cannot tell live from replay.
"""
