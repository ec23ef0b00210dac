"""The planar three-leg model of the paper's Sec. II: R-SLIP legs, stance dynamics, lift-off
events and ballistic flight, spelled out as a hybrid system."""
