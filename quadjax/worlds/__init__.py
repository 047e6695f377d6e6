"""Worlds: the thesis's named scenarios and random training worlds (`quadjax.worlds.scenarios`), the held-out
generalisation families (`quadjax.worlds.families`) and the domain perturbations (`quadjax.worlds.perturb`)."""
