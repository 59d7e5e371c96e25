"""The models shipped with rolldrake (installed as `rolldrake.models`): SDF
fingers and hands, `package.xml` for `package://rolldrake/` URLs, grasp files
(`grasps/`) and scenarios (`scenarios/`). Data only."""
