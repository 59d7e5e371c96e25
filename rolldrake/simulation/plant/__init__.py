"""The physical model, built with the MultibodyPlant's API from a grasp's
numbers: discs (`objects`), planar hands read from SDF (`hand`), hands designed
for a grasp and its motion (`hand_design`, `hand_search`, built by
`generated_hand`), the joint paths along a motion (`workspace`), the Section X hand and table (`lift_hand`),
a run's initial poses (`initial`) and the planar geometry the hands are
built with (`geometry`).

May import `inputs` and `analysis` only."""
