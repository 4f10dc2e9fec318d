"""procmod's web service: FastAPI routes that build, cache and serve recipe models.

Start it with ``python -m service``; the app comes from `service.app.create_app`.
"""
