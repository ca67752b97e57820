"""Formats other tools read and write: QGroundControl `.plan` files (`planfile`), GeoJSON
(`geojson`), MCAP files and Foxglove topics (`mcap`, `foxglove_topics`), and the live Foxglove
WebSocket (`foxglove_live`). They read run records and missions; the flight never imports them."""
