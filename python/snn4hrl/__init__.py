"""snn4hrl from Python: the tasks of *Stochastic Neural Networks for Hierarchical Reinforcement
Learning* (Florensa, Duan, Abbeel, ICLR 2017) as Gymnasium environments, stepped by the Rust
code of the ``snn4hrl`` command line.

Importing the package registers ``snn4hrl/{Robot}{Task}-v0`` for the Swimmer and the Snake on
``Pretrain``, ``Maze0`` ... ``Maze3``, ``Gather`` and ``GatherBenchmark``, and for the Ant on
``Pretrain`` and ``Gather``::

    import gymnasium, snn4hrl
    env = gymnasium.make("snn4hrl/SwimmerGather-v0")
    obs, info = env.reset(seed=1)
    envs = snn4hrl.make_vec("snn4hrl/SwimmerGather-v0", num_envs=16, threads=2)  # native threads
    manager = snn4hrl.SkillEnv("snn4hrl/SwimmerMaze0-v0", skills="pretrained/swimmer-snn-bilinear-a0-s10")
    skill = snn4hrl.load("pretrained/swimmer-snn-bilinear-a0-s10").act(obs[:8], latent=3)

and trains as the command line does, with a callback after every iteration::

    snn4hrl.pretrain("swimmer-snn-bilinear-mi", "runs/snn", n_iterations=50, callback=print)
    with snn4hrl.Run.resume("runs/snn") as run:    # or step a run yourself
        row = run.iterate()
    snn4hrl.video("runs/snn", "skills.mp4")        # each skill's rollout, captioned
"""

from snn4hrl import _native
from snn4hrl.envs import TaskEnv, env_ids, register_all
from snn4hrl.policy import Policy, load
from snn4hrl.run import Run
from snn4hrl.skills import SkillEnv
from snn4hrl.train import hier, multipolicy, pretrain, train, transition
from snn4hrl.vector import TaskVectorEnv, make_vec
from snn4hrl.video import video

__version__ = _native.__version__
__all__ = [
    "Policy",
    "Run",
    "SkillEnv",
    "TaskEnv",
    "TaskVectorEnv",
    "env_ids",
    "hier",
    "load",
    "make_vec",
    "multipolicy",
    "pretrain",
    "register_all",
    "train",
    "transition",
    "video",
    "__version__",
]

register_all()
