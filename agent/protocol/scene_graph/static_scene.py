"""Static part of the real rcssserver3d 0.7.3 monitor scene (data, recorded from the real server).

Facts recorded by this project from the real 0.7.3 monitor stream (``tests/fixtures/monitor_stream.txt``,
frames 0, 2, 9 and 10; reference section 8): the game-parameter predicates of the full state (its play-mode
list is :data:`agent.protocol.play_modes.PLAY_MODES_TEXT`), the 35 static top-level scene nodes (lights,
field, skybox, goals, walls, corner flags, lines and centre-circle segments) as written in a full state
(``RSG``) and, unchanged, in a partial state (``RDS``), the ball mesh, and the per-body-part children of a
NAO agent subtree (meshes, joint-marker primitives and their material lists). Agent templates hold ``{T}``
(robot type), ``{TEAM}`` (``matTeam`` before init, ``matLeft``/``matRight`` after) and ``{NUM}``
(``matNum`` before init, ``matNum<unum>`` after) for
:meth:`str.format`.
"""

from __future__ import annotations

#: Full-state game parameters, FieldLength ... PassModeDuration, exactly as the real server writes them.
GAME_PARAMETERS_TEXT = (
    '(FieldLength 30)(FieldWidth 20)(FieldHeight 40)(GoalWidth 2.1)(GoalDepth 0.6)(GoalHeight 0.8)(Border'
    'Size 0)(FreeKickDistance 2)(WaitBeforeKickOff 30)(AgentRadius 0.4)(BallRadius 0.042)(BallMass 0.026)'
    '(RuleGoalPauseTime 3)(RuleKickInPauseTime 1)(RuleHalfTime 300)(PassModeMinOppBallDist 1)(PassModeDur'
    'ation 4)'
)

#: Number of static top-level nodes before the ball (the ball is top-level node 35).
STATIC_NODE_COUNT = 35

#: The 35 static top-level nodes as written in a full state (RSG), in the real order.
STATIC_NODES_RSG: tuple[str, ...] = (
    (
        '(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 -10 10 10 1)(nd Light (setDiffuse 1 1 1 1) (setAmbient 0.8 0.8 '
        '0.8 1) (setSpecular 0.1 0.1 0.1 1)))'
    ),
    (
        '(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 10 -10 10 1)(nd Light (setDiffuse 1 1 1 1) (setAmbient 0 0 0 1)'
        ' (setSpecular 0.1 0.1 0.1 1)))'
    ),
    (
        '(nd TRF (SLT -1 -8.74228e-08 -3.82137e-15 0 0 -4.37114e-08 1 0 -8.74228e-08 1 4.37114e-08 -0 0 0 0 1'
        ')(nd StaticMesh (setVisible 1) (load models/naosoccerfield.obj) (sSc 2.5 1 2.5)(resetMaterials None_'
        'rcs-naofield.png)))'
    ),
    (
        '(nd TRF (SLT -1 -8.74228e-08 -3.82137e-15 0 0 -4.37114e-08 1 0 -8.74228e-08 1 4.37114e-08 -0 0 0 0 1'
        ')(nd StaticMesh (setVisible 1) (load models/skybox.obj) (sSc 10 10 10)(resetMaterials Material_skyre'
        'nder_0001.tif Material_skyrender_0002.tif Material_skyrender_0003.tif Material_skyrender_0004.tif Ma'
        'terial_skyrender_0005.tif Material_skyrender_0006.tif)))'
    ),
    (
        '(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 -15.3 0 0.4 1)(nd TRF (SLT -4.37114e-08 1 4.37114e-08 0 0 -4.37'
        '114e-08 1 0 1 4.37114e-08 1.91069e-15 0 0.3 0 -0.4 1)(nd StaticMesh (setVisible 1) (setTransparent) '
        '(load models/leftsoccergoal.obj) (sSc 2.18 0.88 0.68)(resetMaterials naogoalnet yellow)))(nd TRF (SL'
        'T 1 0 0 0 0 1 0 0 0 0 1 0 0 -1.07 0 1))(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 0 1.07 0 1))(nd TRF (SLT'
        ' 1 0 0 0 0 1 0 0 0 0 1 0 -0.28 0 0 1))(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0.42 1))(nd TRF (SLT '
        '1 0 0 0 0 1 0 0 0 0 1 0 0.3 1.05 0.4 1))(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 0.3 -1.05 0.4 1)))'
    ),
    (
        '(nd TRF (SLT -1 -8.74228e-08 -0 -0 8.74228e-08 -1 0 0 0 0 1 0 15.3 0 0.4 1)(nd TRF (SLT -4.37114e-08'
        ' 1 4.37114e-08 0 0 -4.37114e-08 1 0 1 4.37114e-08 1.91069e-15 0 0.3 0 -0.4 1)(nd StaticMesh (setVisi'
        'ble 1) (setTransparent) (load models/rightsoccergoal.obj) (sSc 2.18 0.88 0.68)(resetMaterials naogoa'
        'lnet sky-blue)))(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 0 -1.07 0 1))(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1'
        ' 0 0 1.07 0 1))(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 -0.28 0 0 1))(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 '
        '0 0 0 0.42 1))(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 0.3 1.05 0.4 1))(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 '
        '1 0 0.3 -1.05 0.4 1)))'
    ),
    (
        '(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 -24.99 0 0 1)(nd SMN (setVisible 1) (load StdUnitBox) (sSc 1 51'
        ' 1) (sMat matGrey)))'
    ),
    (
        '(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 24.99 0 0 1)(nd SMN (setVisible 1) (load StdUnitBox) (sSc 1 51 '
        '1) (sMat matGrey)))'
    ),
    (
        '(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 0 25 0 1)(nd SMN (setVisible 1) (load StdUnitBox) (sSc 50.98 1 '
        '1) (sMat matGrey)))'
    ),
    (
        '(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 0 -25 0 1)(nd SMN (setVisible 1) (load StdUnitBox) (sSc 50.98 1'
        ' 1) (sMat matGrey)))'
    ),
    '(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 -15 10 0 1))',
    '(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 -15 -10 0 1))',
    '(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 15 10 0 1))',
    '(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 15 -10 0 1))',
    '(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1))',
    '(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1))',
    '(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1))',
    '(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1))',
    '(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1))',
    '(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1))',
    '(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1))',
    '(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1))',
    '(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1))',
    '(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1))',
    '(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1))',
    '(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1))',
    '(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1))',
    '(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1))',
    '(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1))',
    '(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1))',
    '(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1))',
    '(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1))',
    '(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1))',
    '(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1))',
    '(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1))',
)

#: The same 35 nodes as written in a partial state (RDS) when nothing changed (they never change).
STATIC_NODES_RDS: tuple[str, ...] = (
    '(nd(nd))',
    '(nd(nd))',
    '(nd(nd StaticMesh))',
    '(nd(nd StaticMesh))',
    '(nd(nd(nd StaticMesh))(nd)(nd)(nd)(nd)(nd)(nd))',
    '(nd(nd(nd StaticMesh))(nd)(nd)(nd)(nd)(nd)(nd))',
    '(nd(nd SMN))',
    '(nd(nd SMN))',
    '(nd(nd SMN))',
    '(nd(nd SMN))',
    '(nd)',
    '(nd)',
    '(nd)',
    '(nd)',
    '(nd)',
    '(nd)',
    '(nd)',
    '(nd)',
    '(nd)',
    '(nd)',
    '(nd)',
    '(nd)',
    '(nd)',
    '(nd)',
    '(nd)',
    '(nd)',
    '(nd)',
    '(nd)',
    '(nd)',
    '(nd)',
    '(nd)',
    '(nd)',
    '(nd)',
    '(nd)',
    '(nd)',
)

#: The ball's mesh node (child of the ball transform, top-level node 35) in a full state.
BALL_MESH_RSG = (
    '(nd StaticMesh (setVisible 1) (load models/soccerball.obj) (sSc 0.042 0.042 0.042)(resetMaterials so'
    'ccerball_rcs-soccerball.png))'
)
#: The ball's mesh node in a partial state.
BALL_MESH_RDS = '(nd StaticMesh)'

#: Agent subtree: (body part, children in a full state (template), children in a partial state), in the
#: real order of the agent top node's children. Type 4 adds ``rtoe`` after ``rfoot`` and ``ltoe`` after
#: ``lfoot`` (see AGENT_TOE_PARTS).
AGENT_PARTS: tuple[tuple[str, str, str], ...] = (
    (
        'torso',
        (
            '(nd TRF (SLT -1 3.82137e-15 8.74228e-08 -0 8.74228e-08 4.37114e-08 1 0 0 1 -4.37114e-08 0 0 0 0 1)(n'
            'd StaticMesh (setVisible 1) (load models/naobody{T}.obj) (sSc 0.1 0.1 0.1)(resetMaterials {NUM} {TEA'
            'M} matType{T} naowhite)))(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1)(nd SMN (setVisible 0) (setTra'
            'nsparent) (load StdUnitCylinder 1 1) (sSc 0.2 0.2 0.02) (sMat matSelect)))'
        ),
        '(nd(nd StaticMesh))(nd(nd SMN))',
    ),
    (
        'neck',
        '(nd SMN (setVisible 1) (load StdCapsule 0.015 0.08) (sSc 1 1 1) (sMat matDarkGrey))',
        '(nd SMN)',
    ),
    (
        'head',
        (
            '(nd TRF (SLT -1 3.82137e-15 8.74228e-08 -0 8.74228e-08 4.37114e-08 1 0 0 1 -4.37114e-08 0 0 0 0 1)(n'
            'd StaticMesh (setVisible 1) (load models/naohead.obj) (sSc 0.1 0.1 0.1)(resetMaterials {TEAM} naobla'
            'ck naogrey naowhite)))'
        ),
        '(nd(nd StaticMesh))',
    ),
    (
        'rshoulder',
        '(nd SMN (setVisible 1) (load StdUnitSphere) (sSc 0.01 0.01 0.01) (sMat matYellow))',
        '(nd SMN)',
    ),
    (
        'rupperarm',
        (
            '(nd StaticMesh (setVisible 1) (load models/rupperarm{T}.obj) (sSc 0.07 0.07 0.07)(resetMaterials {TE'
            'AM} matType{T} naowhite))'
        ),
        '(nd StaticMesh)',
    ),
    (
        'relbow',
        '(nd SMN (setVisible 1) (load StdUnitSphere) (sSc 0.01 0.01 0.01) (sMat matYellow))',
        '(nd SMN)',
    ),
    (
        'rlowerarm',
        (
            '(nd StaticMesh (setVisible 1) (load models/rlowerarm.obj) (sSc 0.05 0.05 0.05)(resetMaterials {TEAM}'
            ' naowhite))'
        ),
        '(nd StaticMesh)',
    ),
    (
        'lshoulder',
        '(nd SMN (setVisible 1) (load StdUnitSphere) (sSc 0.01 0.01 0.01) (sMat matYellow))',
        '(nd SMN)',
    ),
    (
        'lupperarm',
        (
            '(nd StaticMesh (setVisible 1) (load models/lupperarm{T}.obj) (sSc 0.07 0.07 0.07)(resetMaterials {TE'
            'AM} matType{T} naowhite))'
        ),
        '(nd StaticMesh)',
    ),
    (
        'lelbow',
        '(nd SMN (setVisible 1) (load StdUnitSphere) (sSc 0.01 0.01 0.01) (sMat matYellow))',
        '(nd SMN)',
    ),
    (
        'llowerarm',
        (
            '(nd StaticMesh (setVisible 1) (load models/llowerarm.obj) (sSc 0.05 0.05 0.05)(resetMaterials {TEAM}'
            ' naowhite))'
        ),
        '(nd StaticMesh)',
    ),
    (
        'rhip1',
        '(nd SMN (setVisible 1) (load StdUnitSphere) (sSc 0.01 0.01 0.01) (sMat matYellow))',
        '(nd SMN)',
    ),
    (
        'rhip2',
        '(nd SMN (setVisible 1) (load StdUnitSphere) (sSc 0.01 0.01 0.01) (sMat matYellow))',
        '(nd SMN)',
    ),
    (
        'rthigh',
        (
            '(nd StaticMesh (setVisible 1) (load models/rthigh.obj) (sSc 0.07 0.07 0.07)(resetMaterials {NUM} {TE'
            'AM} naowhite))'
        ),
        '(nd StaticMesh)',
    ),
    (
        'rshank',
        (
            '(nd StaticMesh (setVisible 1) (load models/rshank{T}.obj) (sSc 0.08 0.08 0.08)(resetMaterials {TEAM}'
            ' matType{T} naowhite))'
        ),
        '(nd StaticMesh)',
    ),
    (
        'rankle',
        '(nd SMN (setVisible 1) (load StdUnitSphere) (sSc 0.01 0.01 0.01) (sMat matRed))',
        '(nd SMN)',
    ),
    (
        'rfoot',
        (
            '(nd StaticMesh (setVisible 1) (load models/rfoot.obj) (sSc 0.08 0.08 0.08)(resetMaterials {TEAM} nao'
            'white))'
        ),
        '(nd StaticMesh)',
    ),
    (
        'lhip1',
        '(nd SMN (setVisible 1) (load StdUnitSphere) (sSc 0.01 0.01 0.01) (sMat matYellow))',
        '(nd SMN)',
    ),
    (
        'lhip2',
        '(nd SMN (setVisible 1) (load StdUnitSphere) (sSc 0.01 0.01 0.01) (sMat matYellow))',
        '(nd SMN)',
    ),
    (
        'lthigh',
        (
            '(nd StaticMesh (setVisible 1) (load models/lthigh.obj) (sSc 0.07 0.07 0.07)(resetMaterials {TEAM} na'
            'owhite))'
        ),
        '(nd StaticMesh)',
    ),
    (
        'lshank',
        (
            '(nd StaticMesh (setVisible 1) (load models/lshank{T}.obj) (sSc 0.08 0.08 0.08)(resetMaterials {TEAM}'
            ' matType{T} naowhite))'
        ),
        '(nd StaticMesh)',
    ),
    (
        'lankle',
        '(nd SMN (setVisible 1) (load StdUnitSphere) (sSc 0.01 0.01 0.01) (sMat matRed))',
        '(nd SMN)',
    ),
    (
        'lfoot',
        (
            '(nd StaticMesh (setVisible 1) (load models/lfoot.obj) (sSc 0.08 0.08 0.08)(resetMaterials {TEAM} nao'
            'white))'
        ),
        '(nd StaticMesh)',
    ),
)

#: Type-4 toe parts: (name, inserted after this part, full-state children, partial children). The real
#: capture shows no toe mesh (reference: "no separate toe mesh"); the toe transform is written without
#: children (not captured; an assumption of this stub).
AGENT_TOE_PARTS: tuple[tuple[str, str, str, str], ...] = (('rtoe', 'rfoot', '', ''), ('ltoe', 'lfoot', '', ''))
