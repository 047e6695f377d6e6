"""Action kinds: how the policy's action places the next waypoint. ``offset`` is the thesis's sideways offset
5 m ahead on the path (`quadjax.env.actions.offset`); ``spherical`` a 3-D waypoint around the quadcopter
(`quadjax.env.actions.spherical`). Another kind is one module plus `quadjax.register_action`."""
