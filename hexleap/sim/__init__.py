"""The MuJoCo robot in closed loop: the step loop (warnings checked), runs, benchmark."""
