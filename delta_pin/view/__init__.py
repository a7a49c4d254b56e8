"""The Meshcat viewer: the server process, the scene, live streaming, HTML export."""
