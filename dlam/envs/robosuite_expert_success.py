"""``python -m dlam.envs.robosuite_expert_success``: the command line of
:mod:`dlam.envs.experts.robosuite_success` under its former module path (same options)."""

from dlam.envs.experts.robosuite_success import (
    EXPERT_EPISODE_STEPS,
    ExpertStats,
    main,
    make_expert,
    measure_expert,
)

__all__ = ["EXPERT_EPISODE_STEPS", "ExpertStats", "main", "make_expert", "measure_expert"]

if __name__ == "__main__":
    main()
