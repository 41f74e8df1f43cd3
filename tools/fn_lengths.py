import re,sys,os
# crude: find 'fn name' lines and brace-match to end
def scan(path):
    src=open(path).read()
    lines=src.split('\n')
    res=[]
    in_test=False
    i=0
    for m in re.finditer(r'^[ \t]*(pub(\([^)]*\))? )?(const )?(unsafe )?(extern "C" )?fn ([a-zA-Z0-9_]+)', src, re.M):
        start=src.count('\n',0,m.start())
        # find opening brace
        j=src.find('{', m.end())
        # a declaration without a body ends at a ';' outside brackets first
        depth=0; k=m.end(); decl=False
        while k<j:
            c=src[k]
            if c in '([<': depth+=1
            elif c in ')]>': depth-=1
            elif c==';' and depth<=0: decl=True; break
            k+=1
        if decl: continue
        depth=0;k=j
        while k<len(src):
            c=src[k]
            if c=='{': depth+=1
            elif c=='}':
                depth-=1
                if depth==0: break
            k+=1
        end=src.count('\n',0,k)
        res.append((end-start+1,m.group(6),start+1))
    return res
out=[]
for root,_,files in os.walk(sys.argv[1]):
    for f in files:
        if f.endswith('.rs'):
            p=os.path.join(root,f)
            for n,name,l in scan(p):
                if n>=int(sys.argv[2]): out.append((n,p,l,name))
for x in sorted(out,reverse=True): print(*x)
