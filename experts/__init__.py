"""Expert planners. They see only the world's navigation interface: the navmap (occupancy,
geodesic fields), poses and the action model `step()`; never the renderer."""
