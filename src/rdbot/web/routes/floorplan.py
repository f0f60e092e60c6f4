"""The floor plan: GET /map (size, scales, markers, rooms) and GET /map.png (the walls, rendered once)."""

from typing import Annotated, Any

from fastapi import Depends, FastAPI
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import Response

from rdbot.vocab import Actor
from rdbot.web.auth import auth_dependencies
from rdbot.web.context import WebContext
from rdbot.web.mapimage import map_scale, render_map_png
from rdbot.web.problems import PROBLEMS
from rdbot.web.views import map_info


def add_floorplan_routes(app: FastAPI, ctx: WebContext) -> None:
    """Add /map and /map.png."""
    current_actor, _staff = auth_dependencies(ctx)
    service = ctx.service

    @app.get("/map", tags=["floor plan"], responses=PROBLEMS)
    async def map_metadata(_actor: Annotated[Actor, Depends(current_actor)]) -> dict[str, Any]:
        """The floor plan's size, scales, markers and rooms; the image is at /map.png."""
        return {"ok": True, **map_info(service.site_map, map_scale(service.site_map.walls))}

    @app.get("/map.png", tags=["floor plan"], responses={200: {"content": {"image/png": {}}}, **PROBLEMS},
             response_class=Response)
    async def map_image(_actor: Annotated[Actor, Depends(current_actor)]) -> Response:
        """The floor plan's walls as a PNG (rendered once, then cached)."""
        if ctx.map_png is None:
            ctx.map_png = await run_in_threadpool(render_map_png, service.site_map.walls)
        headers = {"Cache-Control": "private, max-age=3600"}
        return Response(ctx.map_png, media_type="image/png", headers=headers)
