"""relafford-drake: relational 6D affordance graphs for constraint-driven manipulation, on Drake."""

__version__ = "0.1.0"
