"""The HTTP routes, one module per part of the API: log-in, robot and orders, floor plan, pages."""
