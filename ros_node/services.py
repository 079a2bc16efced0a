"""The node's services (``std_srvs/srv/Trigger``): ``~/save_state`` writes the state file
now; ``~/reset_damage`` sets the damage, residue and operating time to zero (and saves).
Both wait for the simulation thread's current batch (the node's live lock)."""

__all__ = ["on_reset_damage", "on_save_state"]


def on_save_state(node, request, response):
    """``~/save_state``: write the state file now."""
    if not node.cfg.state_file:
        response.success, response.message = False, "no state_file parameter set"
        return response
    try:
        with node._live_lock:
            path = node.tick.save()
        response.success, response.message = True, f"saved to {path}"
    except (OSError, ValueError) as exc:
        response.success, response.message = False, f"not saved: {exc}"
    return response


def on_reset_damage(node, request, response):
    """``~/reset_damage``: forget the damage, residue and operating time; save."""
    with node._live_lock:
        node.live.reset_damage()
        node.get_logger().warning("damage, residue and operating time reset to zero "
                                  "(~/reset_damage)")
        if node.cfg.state_file:
            try:
                node.tick.save()
            except (OSError, ValueError) as exc:
                response.success, response.message = False, f"reset, not saved: {exc}"
                return response
    response.success, response.message = True, "damage reset to zero"
    return response
