"""Force elements: applied forces that depend on the state (``Model(force_elements=...)``):
retraction springs (``springs``) and penalty contact (``contact``)."""
