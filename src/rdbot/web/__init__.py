"""The web: the dashboard, its API and WebSocket, staff and patient accounts."""
