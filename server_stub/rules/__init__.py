"""rcssserver3d's world rules around the physics: clock, game state, teams, placement, trainer commands."""
