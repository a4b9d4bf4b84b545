"""The SEMBA attack: shortcut search (MSSA), triggers and poisoning (MTG), attack metrics."""
