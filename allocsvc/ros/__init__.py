"""allocsvc as a ROS 2 node through rmw_zenoh's conventions (``allocsvc serve --ros``).

`type_hash` (RIHS01), `interfaces` (the ``allocsvc_interfaces`` package parsed and hashed),
`cdr` (the compiled codec), `translate` (ROS ↔ the JSON contract), `graph` (keys, tokens,
attachments), `messages` (messages from plain values) and `node` (the node on a Zenoh session).
Nothing here imports the service; the node answers through the codec's ``run_item``.
"""
