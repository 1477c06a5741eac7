#!/usr/bin/env python3
"""The shape rules of src/: no import cycle between files (each module's imports point down,
with `pub use` re-exports followed to the file that defines the name), and no function over
MAX_FN_LINES lines. usage: layering.py SRC_DIR [MAX_FN_LINES]; exit 1 naming each breach.
Reads the source as text (a small parser of `use` trees and braces, not rustc): a rule-of-
thumb check that a change cannot quietly undo."""
import re, os, sys
root=sys.argv[1] if len(sys.argv)>1 else 'src'
MAX_FN_LINES=int(sys.argv[2]) if len(sys.argv)>2 else 80
files={}
for r,_,fs in os.walk(root):
    for f in fs:
        if f.endswith('.rs'):
            p=os.path.join(r,f)
            rel=os.path.relpath(p,root)[:-3].split(os.sep)
            if rel[-1]=='mod': rel=rel[:-1]
            if rel==['lib']: rel=[]
            if rel==['main']: continue
            files[tuple(rel)]=p
texts={}
for m,p in files.items():
    t=open(p).read()
    t=re.split(r'#\[cfg\(test\)\]\s*mod \w+',t)[0]
    texts[m]=t
def children(m):
    return set(re.findall(r'^\s*(?:pub(?:\([^)]*\))?\s+)?mod\s+(\w+)\s*;',texts[m],re.M))
def defines(m,name):
    return re.search(r'^\s*(?:#\[[^\]]*\]\s*)*(?:pub(?:\([^)]*\))?\s+)?(?:const\s+|async\s+|unsafe\s+)*(?:struct|enum|fn|const|static|trait|type|macro_rules!|union)\s+'+re.escape(name)+r'\b',texts[m],re.M) is not None
def parse_uses(m):
    """yield (is_pub, fullpath list, name) for each imported leaf"""
    out=[]
    for um in re.finditer(r'^\s*(pub(?:\([^)]*\))?\s+)?use\s+([^;]+);',texts[m],re.M):
        is_pub=um.group(1) is not None
        body=um.group(2).replace('\n',' ')
        def expand(prefix,s):
            s=s.strip()
            if not s: return
            if '{' in s:
                i=s.index('{'); pre=s[:i].strip().rstrip(':').strip(':')
                inner=s[i+1:s.rindex('}')]
                parts=[];depth=0;cur=''
                for c in inner:
                    if c=='{':depth+=1
                    if c=='}':depth-=1
                    if c==',' and depth==0: parts.append(cur);cur=''
                    else: cur+=c
                parts.append(cur)
                np=prefix+[x for x in pre.split('::') if x]
                for q in parts: expand(np,q)
            else:
                s=s.split(' as ')[0].strip()
                segs=[x for x in s.split('::') if x]
                full=prefix+segs
                if full: out.append((is_pub,full))
        expand([],body)
    return out
def abs_path(m,full):
    full=list(full)
    if full[0]=='crate': return full[1:]
    if full[0]=='self': return list(m)+full[1:]
    if full[0]=='super':
        cur=list(m)
        while full and full[0]=='super': full=full[1:]; cur=cur[:-1]
        return cur+full
    if full[0] in children(m): return list(m)+full
    return None  # external crate
def resolve_item(path,depth=0):
    """path: absolute list ending in item name (or module). returns defining file module"""
    if depth>20: return None
    # module?
    if tuple(path) in files: return tuple(path)
    mod=tuple(path[:-1]); name=path[-1]
    if mod not in files:
        # maybe deeper item inside inline module etc: take longest prefix
        for k in range(len(path)-1,-1,-1):
            if tuple(path[:k]) in files: return tuple(path[:k])
        return None
    if name=='*' : return mod
    if defines(mod,name): return mod
    # re-export?
    for is_pub,full in parse_uses(mod):
        if is_pub and (full[-1]==name or full[-1]=='*'):
            ap=abs_path(mod,full)
            if ap is None: continue
            if full[-1]=='*': ap=ap[:-1]+[name]
            r=resolve_item(ap,depth+1)
            if r: return r
    return mod
edges={}
for m in files:
    tg=set()
    for is_pub,full in parse_uses(m):
        ap=abs_path(m,full)
        if ap is None: continue
        r=resolve_item(ap)
        if r is not None and r!=m and not (is_pub and r[:len(m)]==m): tg.add(r)
    # inline paths crate::a::b::C
    for base,segs in re.findall(r'\b(crate|super)((?:::\w+)+)',re.sub(r'^\s*(pub(\([^)]*\))?\s+)?use\s+[^;]+;','',texts[m],flags=re.M)):
        ap=abs_path(m,[base]+[x for x in segs.split('::') if x])
        if ap:
            r=resolve_item(ap)
            if r and r!=m: tg.add(r)
    edges[m]=tg
index={};low={};st=[];on=set();sccs=[];i=[0]
sys.setrecursionlimit(10000)
def sc(v):
    index[v]=low[v]=i[0];i[0]+=1;st.append(v);on.add(v)
    for w in edges.get(v,()):
        if w not in index: sc(w); low[v]=min(low[v],low[w])
        elif w in on: low[v]=min(low[v],index[w])
    if low[v]==index[v]:
        comp=[]
        while True:
            w=st.pop();on.discard(w);comp.append(w)
            if w==v: break
        if len(comp)>1: sccs.append(comp)
for v in edges:
    if v not in index: sc(v)
for c in sccs:
    print('import cycle: ' + ' <-> '.join('/'.join(x) or 'lib' for x in c))
    for a in c:
        print('   ', '/'.join(a) or 'lib', '->', ['/'.join(b) or 'lib' for b in edges[a] if b in c])

long_fns = []
all_rs = [os.path.join(r, f) for r, _, fs in os.walk(root) for f in fs if f.endswith('.rs')]
for p in sorted(all_rs):
    lines = open(p).read().split('\n')
    for i, l in enumerate(lines):
        m = re.match(r'^(\s*)(pub(\([^)]*\))? )?(const )?(async )?(unsafe )?fn (\w+)', l)
        if not m:
            continue
        depth, started, j = 0, False, i
        while j < len(lines):
            s = re.sub(r'"(\\.|[^"\\])*"', '""', lines[j])
            s = re.sub(r"'(\\.|[^'\\])'", "''", s).split('//')[0]
            for c in s:
                if c == '{':
                    depth += 1
                    started = True
                elif c == '}':
                    depth -= 1
            if started and depth == 0:
                break
            if not started and s.rstrip().endswith(';'):
                break
            j += 1
        if started and j - i + 1 > MAX_FN_LINES:
            long_fns.append(f'{p}:{i + 1} fn {m.group(7)} has {j - i + 1} lines')
for f in long_fns:
    print('too long: ' + f)
print(f'{len(files)} files: {len(sccs)} import cycles, {len(long_fns)} functions over {MAX_FN_LINES} lines')
sys.exit(1 if sccs or long_fns else 0)
