import json, re, sys
def strip(o):
    if isinstance(o, dict):
        return {k: strip(v) for k, v in o.items() if not re.search(r'wall|timing|_us$|elapsed|seconds_per|per_s$', k)}
    if isinstance(o, list): return [strip(x) for x in o]
    return o
p, side = sys.argv[1], sys.argv[2]
t = open(p).read().replace(f'/tmp/eq/{side}', 'OUT')
if p.endswith('.json'):
    print(json.dumps(strip(json.loads(t)), indent=1, sort_keys=True))
else:
    t = re.sub(r'\d+(\.\d+)? ?(s|ms|µs)( wall|\b)', 'T', t)
    print(t)
