from fmpy import simulate_fmu
# released from 2.5 rad without input: it swings down and settles at rest
result = simulate_fmu('pendulum.fmu', stop_time=10.0, output_interval=1e-2,
                      start_values={'x0[1]': 2.5}, output=['x[1]', 'y'])
print(result['x[1]'][-1])
