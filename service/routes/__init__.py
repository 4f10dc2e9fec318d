"""The service's routers: recipes (made per registry), models and health."""
