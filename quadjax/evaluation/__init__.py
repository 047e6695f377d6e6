"""Evaluation: compiled episode runners and the thesis's metrics (`quadjax.evaluation.episodes`), recorded
flights (`quadjax.evaluation.rollout`), the robustness sweeps and the figures."""
