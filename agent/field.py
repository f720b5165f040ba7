"""The soccer field of rcssserver3d 0.7.3: one source for every field, goal, wall and ball number.

Frames: world/field x towards the right goal, y to the top touch line, z up, origin at the
centre spot on the ground; metres, degrees. The left goal is the one at negative x.

Where the numbers come from (the real server's own scripts, ``share/rcssserver3d/``):

* ``naosoccersim.rb`` sets the soccer variables: ``FieldLength`` 30, ``FieldWidth`` 20,
  ``GoalWidth`` 2.1, ``GoalDepth`` 0.6, ``GoalHeight`` 0.8, ``PenaltyLength`` 1.8,
  ``PenaltyWidth`` 3.9, ``FreeKickDistance`` 2, ``FreeKickMoveDist`` 2.5, ``BallRadius`` 0.042,
  ``BallMass`` 0.026.
* ``rsg/agent/nao/soccer.rsg`` places the goals at x = ±(FieldLength/2 + GoalDepth/2) (the
  right one turned by 180°), the four border walls (1 m cubes stretched along the side:
  ``SideExt`` 1, ``BorderLength`` = 0.333 FieldLength, ``BorderWidth`` = 0.75 FieldWidth, each
  wall centred at z = 0 and at the field's half size plus the border), the field lines, the
  penalty areas (its width is ``PenaltyWidth + GoalWidth``) and the centre circle, whose radius
  is ``FreeKickDistance``.
* ``rsg/agent/nao/goal.rsg`` builds one goal around its centre (x, 0, GoalHeight/2): two side
  posts (boxes GoalDepth x ``BarDiameter`` 0.04 x GoalHeight at y = ±(GoalWidth/2 +
  BarDiameter/2)), a back wall (0.04 x GoalWidth x GoalHeight, GoalDepth/2 - BarDiameter/2
  behind the centre), a top plate (GoalDepth x (GoalWidth + 2 BarDiameter) x 0.04 at
  z = GoalHeight + BarDiameter/2) and the goal flags ``G1L`` ... at the front corners under
  the bar: (goal line, ±GoalWidth/2, GoalHeight).

Three different half-widths belong to a goal, and each has its own name here:
:data:`GOAL_HALF_WIDTH_M` (1.05, the mouth between the posts' inner faces: scoring and the
``G`` flags), :data:`GOAL_POST_CENTRE_Y_M` (1.07, where the post boxes are centred) and
:data:`GOAL_OUTER_HALF_WIDTH_M` (1.09, the posts' outer faces: what a walking robot bumps into).
"""

from __future__ import annotations

__all__ = [
    "BALL_MASS_KG",
    "BALL_RADIUS_M",
    "BORDER_LENGTH_M",
    "BORDER_WIDTH_M",
    "CENTRE_CIRCLE_RADIUS_M",
    "CORNER_FLAGS_M",
    "FIELD_HALF_LENGTH_M",
    "FIELD_HALF_WIDTH_M",
    "FIELD_LENGTH_M",
    "FIELD_WIDTH_M",
    "FREE_KICK_DISTANCE_M",
    "FREE_KICK_MOVE_DIST_M",
    "GOAL_BACK_WALL_OFFSET_M",
    "GOAL_BAR_DIAMETER_M",
    "GOAL_CENTRE_X_M",
    "GOAL_DEPTH_M",
    "GOAL_FLAGS_M",
    "GOAL_HALF_WIDTH_M",
    "GOAL_HEIGHT_M",
    "GOAL_KICK_DIST_M",
    "GOAL_OUTER_HALF_WIDTH_M",
    "GOAL_OUTER_X_M",
    "GOAL_POST_CENTRE_Y_M",
    "GOAL_WIDTH_M",
    "PENALTY_AREA_HALF_WIDTH_M",
    "PENALTY_LENGTH_M",
    "PENALTY_WIDTH_M",
    "WALL_CENTRE_X_M",
    "WALL_CENTRE_Y_M",
    "WALL_INNER_X_M",
    "WALL_INNER_Y_M",
    "WALL_LENGTH_X_M",
    "WALL_LENGTH_Y_M",
    "WALL_THICKNESS_M",
    "heading_to_yaw_deg",
]

# --- field (naosoccersim.rb) -------------------------------------------------------------

#: Field length along x, goal line to goal line, m (``FieldLength``).
FIELD_LENGTH_M = 30.0
#: Field width along y, touch line to touch line, m (``FieldWidth``).
FIELD_WIDTH_M = 20.0
#: Half of :data:`FIELD_LENGTH_M`: |x| of the goal lines, m.
FIELD_HALF_LENGTH_M = FIELD_LENGTH_M / 2
#: Half of :data:`FIELD_WIDTH_M`: |y| of the touch lines, m.
FIELD_HALF_WIDTH_M = FIELD_WIDTH_M / 2
#: Depth of the penalty area from the goal line, m (``PenaltyLength``).
PENALTY_LENGTH_M = 1.8
#: ``PenaltyWidth`` of naosoccersim.rb, m: the penalty area is this plus the goal width wide.
PENALTY_WIDTH_M = 3.9
#: Radius of the centre circle = ``FreeKickDistance`` (soccer.rsg draws the ring with it), m.
FREE_KICK_DISTANCE_M = 2.0
CENTRE_CIRCLE_RADIUS_M = FREE_KICK_DISTANCE_M
#: Distance behind the ball a robot is moved to when it blocks a free kick or drop ball, m
#: (``FreeKickMoveDist``).
FREE_KICK_MOVE_DIST_M = 2.5
#: Distance from the goal line at which the ball is put for a goal kick, m (``GoalKickDist``).
GOAL_KICK_DIST_M = 1.0

# --- goals (naosoccersim.rb, goal.rsg, soccer.rsg) ---------------------------------------

#: Goal mouth, inner face to inner face of the posts, m (``GoalWidth``).
GOAL_WIDTH_M = 2.1
#: Goal depth behind the goal line, m (``GoalDepth``).
GOAL_DEPTH_M = 0.6
#: Goal height, ground to the underside of the top plate, m (``GoalHeight``).
GOAL_HEIGHT_M = 0.8
#: Thickness of the posts, back wall and top plate, m (goal.rsg ``BarDiameter``).
GOAL_BAR_DIAMETER_M = 0.04
#: |y| of the posts' inner faces: the ball scores between them; also the G flags' |y|, m
#: (goal.rsg ``GoalHalfWidth``).
GOAL_HALF_WIDTH_M = GOAL_WIDTH_M / 2
#: |y| of the centres of the post collision boxes, m (goal.rsg: GoalHalfWidth + BarRadius).
GOAL_POST_CENTRE_Y_M = GOAL_HALF_WIDTH_M + GOAL_BAR_DIAMETER_M / 2
#: |y| of the posts' outer faces (also the top plate's half length), m.
GOAL_OUTER_HALF_WIDTH_M = GOAL_HALF_WIDTH_M + GOAL_BAR_DIAMETER_M
#: |x| of a goal's centre (goal.rsg's origin; the boxes are centred there in x), m
#: (soccer.rsg ``LeftGoalX`` = -(FieldHalfLength + GoalHalfDepth)).
GOAL_CENTRE_X_M = FIELD_HALF_LENGTH_M + GOAL_DEPTH_M / 2
#: How far behind the goal centre the back wall's centre is, m (goal.rsg: GoalHalfDepth - BarRadius).
GOAL_BACK_WALL_OFFSET_M = GOAL_DEPTH_M / 2 - GOAL_BAR_DIAMETER_M / 2
#: |x| of the back of a goal's collision boxes (posts and back wall end there), m.
GOAL_OUTER_X_M = FIELD_HALF_LENGTH_M + GOAL_DEPTH_M

# --- border walls (soccer.rsg) -----------------------------------------------------------

#: Thickness and height of the border walls (1 m boxes centred at z = 0), m (``SideExt``).
WALL_THICKNESS_M = 1.0
#: Floor between a goal line and the wall behind it, m (``BorderLength`` = 0.333 FieldLength).
BORDER_LENGTH_M = FIELD_LENGTH_M * 0.333
#: Floor between a touch line and the wall beside it, m (``BorderWidth`` = 0.75 FieldWidth).
BORDER_WIDTH_M = FIELD_WIDTH_M * 0.75
#: |x| of the centres of the left and right walls, m (24.99).
WALL_CENTRE_X_M = FIELD_HALF_LENGTH_M + BORDER_LENGTH_M
#: |y| of the centres of the top and bottom walls, m (25).
WALL_CENTRE_Y_M = FIELD_HALF_WIDTH_M + BORDER_WIDTH_M
#: Length of the top and bottom walls (along x), m (``SideLength``, 50.98).
WALL_LENGTH_X_M = WALL_THICKNESS_M + FIELD_LENGTH_M + 2 * BORDER_LENGTH_M
#: Length of the left and right walls (along y), m (``SideWidth``, 51).
WALL_LENGTH_Y_M = WALL_THICKNESS_M + FIELD_WIDTH_M + 2 * BORDER_WIDTH_M
#: |x| of the inner faces of the left and right walls, m (24.49).
WALL_INNER_X_M = WALL_CENTRE_X_M - WALL_THICKNESS_M / 2
#: |y| of the inner faces of the top and bottom walls, m (24.5).
WALL_INNER_Y_M = WALL_CENTRE_Y_M - WALL_THICKNESS_M / 2

#: Half width of the penalty area, m (soccer.rsg: (PenaltyWidth + GoalWidth) / 2 = 3).
PENALTY_AREA_HALF_WIDTH_M = (PENALTY_WIDTH_M + GOAL_WIDTH_M) * 0.5

# --- ball (naosoccersim.rb) --------------------------------------------------------------

#: Ball radius, m (``BallRadius``).
BALL_RADIUS_M = 0.042
#: Ball mass, kg (``BallMass``).
BALL_MASS_KG = 0.026

# --- landmarks the NAO sees (soccer.rsg, goal.rsg flag_no_viz) ----------------------------

#: Corner flags on the ground, world frame, m. Names are absolute (no team flip).
CORNER_FLAGS_M: dict[str, tuple[float, float, float]] = {
    "F1L": (-FIELD_HALF_LENGTH_M, FIELD_HALF_WIDTH_M, 0.0),
    "F2L": (-FIELD_HALF_LENGTH_M, -FIELD_HALF_WIDTH_M, 0.0),
    "F1R": (FIELD_HALF_LENGTH_M, FIELD_HALF_WIDTH_M, 0.0),
    "F2R": (FIELD_HALF_LENGTH_M, -FIELD_HALF_WIDTH_M, 0.0),
}
#: Goal flags: the goal mouth's top corners on the goal line, world frame, m (``G1L`` ... ``G2R``;
#: 1 = top side, y > 0).
GOAL_FLAGS_M: dict[str, tuple[float, float, float]] = {
    "G1L": (-FIELD_HALF_LENGTH_M, GOAL_HALF_WIDTH_M, GOAL_HEIGHT_M),
    "G2L": (-FIELD_HALF_LENGTH_M, -GOAL_HALF_WIDTH_M, GOAL_HEIGHT_M),
    "G1R": (FIELD_HALF_LENGTH_M, GOAL_HALF_WIDTH_M, GOAL_HEIGHT_M),
    "G2R": (FIELD_HALF_LENGTH_M, -GOAL_HALF_WIDTH_M, GOAL_HEIGHT_M),
}


def heading_to_yaw_deg(heading_deg: float) -> float:
    """Torso yaw for a heading, deg, not wrapped.

    A heading is measured from world +x, counter-clockwise (beam ``rot``, trial headings); the
    torso yaw is the angle of the rotation Rz(yaw) applied to the robot model, which faces
    world +y at yaw 0 (the trainer ``move`` ROT and ``NaoWorld`` convention): yaw = heading - 90.
    """
    return heading_deg - 90.0
