"""Execution of planned paths by the arm on the true object in SAPIEN, with what it cost.

The grasp is a constraint, as simulators commonly do it: once the gripper stands at the
contact point, a 6-DoF spring drive (SAPIEN ``create_drive``) ties the gripper's tip to the
handle where it stands, so that the handle follows the hand only as far as the true joint
lets it. The arm's joints are driven to the IK solution of each waypoint. Before each joint
the arm is put at the grasp configuration (no approach motion: the paths are what is
measured), and the object's links do not collide with the arm.

Per joint it measures: the opening the true joint reached against the target, IK failures,
the largest distance between a planned waypoint and where the held point of the handle
really is (the deviation), the largest spring force that deviation cost, and how far the
plan leaves the path the true mechanism allows (geometry alone). With ``adapt`` set, the loop
is closed: the path ahead is refitted to where the held handle has gone (``adapt.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from pipeline.geometry import invert
from pipeline.oksm import OKSM
from pipeline.planning.adapt import AdaptConfig, adapted
from pipeline.planning.outcome import ExecutionResult, JointOutcome
from pipeline.planning.paths import JointPath, PathConfig, distance_to_true_path, plan
from pipeline.planning.placement import rolled, search_stand
from pipeline.planning.robot import IKSolver, RobotConfig, load_robot
from pipeline.sim.objects import SimObject
from pipeline.sim.render.sapien_camera import add_camera

Array = NDArray[np.float64]


@dataclass(frozen=True)
class ExecutionConfig:
    """How the simulated execution runs and what counts as success."""

    timestep: float = 1 / 250
    """Physics step, seconds."""
    steps_per_waypoint: int = 10
    """Physics steps between two waypoints (a 1° or 1 cm step then takes 40 ms: 25°/s, 25 cm/s)."""
    grasp_stiffness: float = 3000.0
    """Grasp spring stiffness, N/m (translation)."""
    grasp_damping: float = 60.0
    """Grasp spring damping, N·s/m."""
    grasp_turn_stiffness: float = 60.0
    """Grasp spring stiffness in rotation, N·m/rad."""
    joint_damping: float = 0.5
    """Damping of the object's joints (the resistance a door or drawer puts up)."""
    success_share: float = 0.9
    """Share of the target opening that must be reached."""
    max_deviation: float = 0.03
    """Largest deviation, metres, between planned waypoints and the held point of the handle."""
    move_base: bool = True
    """Where no one stand of the base serves every joint, move it to each joint's best stand."""
    max_joint_step: float = 0.3
    """Largest arm joint change (rad) between waypoints; a bigger one is made by a regrasp."""
    rolls_deg: tuple[float, ...] = (0.0, 90.0, 180.0, 270.0, 45.0, 135.0, 225.0, 315.0)
    """Turns of the gripper about its approach axis tried at each grasp."""
    shader: str = "minimal"
    """SAPIEN camera shader of the pictures, ``minimal`` or ``default`` (PBR); pictures only."""
    adapt: AdaptConfig | None = None
    """Closed loop: the path ahead refitted to the held handle's path (``adapt.py``); None: open loop."""


def _sapien_pose(matrix: Array) -> Any:
    import sapien

    return sapien.Pose(np.asarray(matrix, np.float32))


def _matrix(pose: Any) -> Array:
    return np.asarray(pose.to_transformation_matrix(), np.float64)


class Execution:
    """A SAPIEN scene holding the true object and the arm."""

    def __init__(
        self,
        obj: SimObject,
        robot: RobotConfig,
        config: ExecutionConfig,
        camera: tuple[int, int] | None = None,
        paths: PathConfig | None = None,
    ) -> None:
        import sapien

        self.obj, self.config, self.robot_config = obj, config, robot
        self.paths = paths or PathConfig()
        sapien.render.set_log_level("error")  # the Sawyer's meshes warn on every load (harmless)
        self.scene = sapien.Scene()
        self.scene.set_timestep(config.timestep)
        self.scene.set_ambient_light([0.5, 0.5, 0.5])
        self.scene.add_directional_light([0.3, 0.4, -1.0], [0.7, 0.7, 0.7])
        loader = self.scene.create_urdf_loader()
        loader.fix_root_link = True
        self.object = loader.load(str(obj.urdf))
        self.object_joints = {j.get_name(): j for j in self.object.get_active_joints()}
        for joint in self.object_joints.values():
            joint.set_drive_property(0.0, config.joint_damping)
            joint.set_friction(0.0)
        self.object_links = {link.get_name(): link for link in self.object.get_links()}
        self.active = [j.get_name() for j in self.object.get_active_joints()]
        closed = obj.closed_qpos()
        self.object.set_qpos(
            np.asarray([closed[obj.articulation.actuated.index(n)] for n in self.active], np.float32)
        )
        self.robot = load_robot(self.scene, robot)
        self.arm_joints = self.robot.get_active_joints()
        self.tip = next(link for link in self.robot.get_links() if link.get_name() == robot.end_effector)
        for link in self.object.get_links():  # the grasp constraint is the only contact
            for shape in link.get_collision_shapes():
                shape.set_collision_groups([1, 1, 0b10, 0])
        for link in self.robot.get_links():
            for shape in link.get_collision_shapes():
                groups = shape.get_collision_groups()
                shape.set_collision_groups([groups[0], groups[1], groups[2] | 0b10, groups[3]])
        self.camera = None
        if camera is not None:
            self._paint()
            self.camera = add_camera(
                self.scene, "view", camera[0], camera[1], math.radians(55), 0.05, 20.0, config.shader
            )
        self.ik = IKSolver(self.robot, robot)

    def _paint(self) -> None:
        """Colours for pictures (the URDFs carry none): a dark floor, the object's base in
        grey, its moving links in blue, so that parts stand out from the background."""
        import sapien

        floor = self.scene.create_actor_builder()
        low = self.obj.lowest_z()
        floor.add_box_visual(
            sapien.Pose([0.0, 0.0, low - 0.007]),
            [20.0, 20.0, 0.005],
            material=sapien.render.RenderMaterial(base_color=[0.32, 0.3, 0.28, 1.0]),
        )
        floor.build_kinematic(name="floor")
        for link in self.object.get_links():
            colour = [0.62, 0.6, 0.56, 1.0] if link.get_parent() is None else [0.35, 0.55, 0.8, 1.0]
            for component in link.entity.components:
                if isinstance(component, sapien.render.RenderBodyComponent):
                    for shape in component.render_shapes:
                        for part in shape.get_parts() if hasattr(shape, "get_parts") else [shape]:
                            part.material.set_base_color(colour)

    def joint_value(self, name: str) -> float:
        """Current value of the object's joint ``name``."""
        return float(self.object.get_qpos()[self.active.index(name)])

    def place(self, paths: list[JointPath], prune: bool = True) -> tuple[int, list[tuple[float, Array]]]:
        """Stand the base where IK reaches the most waypoints (``placement.search_stand``);
        returns the sampled waypoints missed there (100 per unreachable grasp), and per path
        the gripper roll (deg) and the arm configuration at the grasp that follow it best."""
        missed, world_from_base, grips = search_stand(
            self.ik, paths, self.obj.front, self.robot_config, self.config.rolls_deg, prune
        )
        self.ik.world_from_base = world_from_base
        self.robot.set_root_pose(_sapien_pose(world_from_base))
        return missed, grips

    def _grasp(self, handle: Any, anchor: Array | None = None) -> tuple[Any, Array]:
        """Tie the gripper's tip to ``anchor`` (handle frame; None: where the tip is now) with
        the grasp spring; returns the drive and the anchor."""
        import sapien

        if anchor is None:
            anchor = invert(_matrix(handle.entity_pose)) @ _matrix(self.tip.entity_pose)
        drive = self.scene.create_drive(self.tip, sapien.Pose(), handle, _sapien_pose(anchor))
        for axis in ("x", "y", "z"):
            getattr(drive, f"set_drive_property_{axis}")(
                self.config.grasp_stiffness, self.config.grasp_damping
            )
        stiffness = self.config.grasp_turn_stiffness
        drive.set_drive_property_slerp(stiffness, stiffness / 20)
        return drive, anchor

    def _drive_to(self, q: Array) -> None:
        for joint, value in zip(self.arm_joints, q, strict=True):
            joint.set_drive_target(float(value))

    def run_joint(
        self, path: JointPath, grip: tuple[float, Array], true_joint: str, true_axis: Any, frames: list[int]
    ) -> tuple[JointOutcome, list[NDArray[np.uint8]]]:
        """Grasp, follow ``path`` (gripper turned by ``grip``'s roll, the arm seeded by its
        configuration), release; measured against the true joint ``true_joint`` (its OKSM
        joint ``true_axis`` for the path error)."""
        config = self.config
        target = abs(path.target)
        outcome = JointOutcome(
            path.index, true_joint, path.joint.type.value, target, waypoints=len(path.poses)
        )
        pictures: list[NDArray[np.uint8]] = []
        roll, seed = grip
        poses = np.array([rolled(p, roll) for p in path.poses])
        q = self.ik.solve(poses[0], seed)
        if q is None:
            outcome.reason = "unreachable: no IK solution at the grasp"
            return outcome, pictures
        self.robot.set_qpos(q.astype(np.float32))
        self.robot.set_qvel(np.zeros(len(q), np.float32))
        self._drive_to(q)
        contact = self.obj.operations[[op.joint for op in self.obj.operations].index(true_joint)].contact
        handle = self.object_links[contact.link]
        tip_pose = _matrix(self.tip.entity_pose)
        drive, held_in_handle = self._grasp(handle)  # the point the hand takes, handle frame
        start_value = self.joint_value(true_joint)
        if true_axis is not None:
            outcome.path_error = float(
                distance_to_true_path(path.positions, true_axis, tip_pose[:3, 3]).max()
            )
        current = q
        held_path = [tip_pose[:3, 3]]
        k = 0
        while k < len(poses):
            pose = poses[k]
            solution = self.ik.solve(pose, current) if k else current
            if solution is None or float(np.abs(solution - current).max()) > config.max_joint_step:
                # this arm branch ends here: another may go on, after letting go, moving the
                # arm over and taking the same point of the handle again (a regrasp)
                other = self.ik.solve_near(pose, current)
                if other is not None and float(np.abs(other - current).max()) > config.max_joint_step:
                    handle.entity.remove_component(drive)
                    self.object.set_qvel(np.zeros(self.object.dof, np.float32))  # let go: it stops
                    self.robot.set_qpos(other.astype(np.float32))
                    self.robot.set_qvel(np.zeros(len(other), np.float32))
                    self._drive_to(other)
                    drive, _ = self._grasp(handle, held_in_handle)  # the same point, pulled to the hand
                    outcome.regrasps += 1
                solution = other
            if solution is None:
                outcome.ik_failures += 1
            else:
                current = solution
            self._drive_to(current)
            for _ in range(config.steps_per_waypoint):
                self.scene.step()
            handle_pose = _matrix(handle.entity_pose)
            held = (handle_pose @ held_in_handle)[:3, 3]
            tip = _matrix(self.tip.entity_pose)[:3, 3]
            gap = float(np.linalg.norm(pose[:3, 3] - held))
            outcome.deviation = max(outcome.deviation, gap)
            stretch = float(np.linalg.norm(tip - held))
            outcome.force = max(outcome.force, config.grasp_stiffness * stretch)
            if k in frames:
                pictures.append(self.picture())
            held_path.append(held)
            k += 1
            if config.adapt is not None and k < len(poses):
                poses = adapted(
                    poses, k, path, tip_pose, np.asarray(held_path), outcome, gap, config.adapt, self.paths
                )
        outcome.waypoints = len(poses)
        outcome.reached = abs(self.joint_value(true_joint) - start_value)
        handle.entity.remove_component(drive)
        for _ in range(config.steps_per_waypoint):
            self.scene.step()
        if outcome.share < config.success_share:
            outcome.reason = f"opened {100 * outcome.share:.0f}% of the target"
        elif outcome.deviation > config.max_deviation:
            outcome.reason = f"deviation {100 * outcome.deviation:.1f} cm over the threshold"
        return outcome, pictures

    def look(self) -> None:
        """Point the picture camera at the object and the arm from the side."""
        if self.camera is None:
            return
        from pipeline.sim.camera import look_at
        from pipeline.sim.render.sapien_renderer import OPENCV_FROM_SAPIEN

        centre, radius = self.obj.bounds()
        base = self.ik.world_from_base[:3, 3]
        middle = (centre + base) / 2
        forward = base - centre
        side = np.cross([0.0, 0.0, 1.0], forward)
        side /= max(float(np.linalg.norm(side)), 1e-9)
        distance = 1.2 * (float(np.linalg.norm(forward)) / 2 + radius) + 0.8
        eye = middle + side * distance + np.array([0.0, 0.0, 0.5 * radius + 0.4]) + forward * 0.3
        pose = look_at(eye, middle)
        pose[:3, :3] = pose[:3, :3] @ OPENCV_FROM_SAPIEN
        self.camera.entity.set_pose(_sapien_pose(pose))

    def picture(self) -> NDArray[np.uint8]:
        """The picture camera's colour image."""
        assert self.camera is not None
        self.scene.update_render()
        self.camera.take_picture()
        colour = self.camera.get_picture("Color")[..., :3]
        return (np.clip(colour, 0, 1) * 255 + 0.5).astype(np.uint8)


def execute(
    obj: SimObject,
    planned: OKSM,
    grasps: list[Array],
    truth: OKSM,
    robot: RobotConfig,
    paths_config: PathConfig,
    config: ExecutionConfig,
    pictures: int = 0,
) -> ExecutionResult:
    """Plan ``planned`` (world frame) from ``grasps`` and run it with the arm on the true
    ``obj``; planned joint k works the handle of ``obj``'s k-th operated joint (``truth`` is
    that object's true OKSM, world frame, for the path error). ``pictures`` > 0 keeps that
    many pictures per joint (needs a working renderer)."""
    paths = plan(planned, grasps, paths_config)
    result = ExecutionResult(obj.object_id, obj.category)
    execution = Execution(obj, robot, config, (480, 360) if pictures else None, paths_config)
    missed, grips = execution.place(paths)
    # no one stand serves every joint: the base moves to the best stand of each joint in turn
    moving = missed > 0 and len(paths) > 1 and config.move_base
    result.reachable = missed < 100 or moving
    execution.look()
    if pictures:
        result.frames.append(execution.picture())
    for path, grip in zip(paths, grips, strict=True):
        if path.index >= len(obj.operations):
            result.joints.append(
                JointOutcome(path.index, "", path.joint.type.value, abs(path.target), reason="no such handle")
            )
            continue
        if moving:
            missed_here, (grip,) = execution.place([path])
            if missed_here >= 100:
                result.joints.append(
                    JointOutcome(
                        path.index,
                        "",
                        path.joint.type.value,
                        abs(path.target),
                        reason="unreachable: no stand",
                    )
                )
                continue
        true_joint = obj.operations[path.index].joint
        true_axis = truth.joints[path.index] if path.index < truth.dof else None
        frames = (
            set(np.linspace(1, len(path.poses) - 1, pictures).round().astype(int).tolist())
            if pictures
            else set()
        )
        outcome, images = execution.run_joint(path, grip, true_joint, true_axis, sorted(frames))
        outcome.base_moved = moving
        result.joints.append(outcome)
        result.frames += images
    return result
