"""Robot navigation among people and groups: the ``simcrowd/GroupNav-v0`` environment and
its policies (:mod:`simcrowd.nav.policies`)."""
